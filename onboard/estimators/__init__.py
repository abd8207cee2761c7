"""Pure estimators: battery state and RUL, wind, and the remaining mission (time passed in)."""

from __future__ import annotations

from onboard.estimators.auxiliary import AuxiliaryEstimator as AuxiliaryEstimator
from onboard.estimators.auxiliary import LegBudget as LegBudget
from onboard.estimators.auxiliary import MissionItemPlan as MissionItemPlan
from onboard.estimators.auxiliary import RemainingMission as RemainingMission
from onboard.estimators.battery import BatteryEstimate as BatteryEstimate
from onboard.estimators.battery import BatteryEstimator as BatteryEstimator
from onboard.estimators.battery import BatteryFilterParams as BatteryFilterParams
from onboard.estimators.cell_model import CellModel as CellModel
from onboard.estimators.rul import EodPrediction as EodPrediction
from onboard.estimators.rul import PowerProfile as PowerProfile
from onboard.estimators.rul import predict_eod as predict_eod
from onboard.estimators.wind import WindEstimate as WindEstimate
from onboard.estimators.wind import WindEstimator as WindEstimator

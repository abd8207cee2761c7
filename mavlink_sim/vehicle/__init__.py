"""The simulated vehicle, pure (no I/O, no clock of its own): the multirotor model, its
kinematics, power and wind, the scenario's fault, the mission rows it flies and the records it
hands out."""

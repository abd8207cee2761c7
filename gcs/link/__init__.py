"""The GCS's MAVLink edge: connections by URL, a dispatch table, the mission protocol on wall time.

The only part of gcs that imports pymavlink (through ``connection``).
"""

from gcs.link.connection import MavLink as MavLink, check_url as check_url
from gcs.link.dispatch import Dispatcher as Dispatcher
from gcs.link.router import Router as Router
from gcs.link.transfers import (
    RttBook as RttBook,
    Target as Target,
    UploadError as UploadError,
    VerifiedUpload as VerifiedUpload,
    download as download,
    upload_verified as upload_verified,
)

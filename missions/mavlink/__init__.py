"""Our MAVLink dialect and the pure mission-protocol state machines.

The only part of ``missions`` that imports pymavlink. The generated dialect module is large, so
this package re-exports nothing eagerly: import the submodule you need.
"""

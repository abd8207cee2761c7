"""One vehicle's MAVLink side: its UDP links, the router between them, commands, telemetry and
flight modes on the wire, and hostile input to check them with."""

"""dolphin-gcs: the ground station — operate any MAVLink vehicle (missions, commands,
parameters, live monitor, telemetry logs, tracking reports and plots).

``client/`` speaks the MAVLink services, one module each; ``cli/`` is the command line, one
module per command group (a new front end, such as a browser view, is one more group over
the same client). Experiments on the simulator (dolphin-sitl: runs, sweeps, the paper's
study) are the other room, ``sitl_runner``; it drives the vehicle through this package's
client. Nothing here imports it, except ``dolphin-gcs experiment``, which hands the command
over to it.
"""

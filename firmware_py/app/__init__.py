"""dolphin-fw: the firmware as a process (the vehicle around the controller, its links,
and the lockstep / real-time loops)."""

"""robodolphin firmware: the vehicle controller, written as it would run on the MCU."""

"""robodolphin SITL plant: the physics of the robotic dolphin. Never imports firmware_py."""

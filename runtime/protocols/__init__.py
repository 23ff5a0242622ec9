"""Wire protocols shared by the emulators and the robot-side drivers."""

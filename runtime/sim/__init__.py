"""The simulated robot: world physics, device emulators on pseudo-terminals, cameras."""

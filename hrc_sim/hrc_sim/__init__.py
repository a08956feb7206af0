"""Simulated Elfin 5 with command delay and limits, scenarios, synthetic D415 camera and bag replay."""

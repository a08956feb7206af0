"""The hrc command-line tool, launcher, parameter files and DDS profile."""

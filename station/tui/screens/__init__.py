"""Screens: machine console, queue, planner, log, and the modal dialogs they open."""

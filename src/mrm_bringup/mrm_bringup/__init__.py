"""Bring-up of the mrm node graph: the Jazzy launch files and the composed control process."""

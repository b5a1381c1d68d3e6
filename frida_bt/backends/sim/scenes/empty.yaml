# The table alone: for calibration and tests that place their own objects.
name: empty
description: the table and nothing on it
objects: []

# firmware/: the end-effector board's program. May depend on shared/ only.

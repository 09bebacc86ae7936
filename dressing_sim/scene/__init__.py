"""MuJoCo scene parts: the person, the jacket, the robot and their assembly."""

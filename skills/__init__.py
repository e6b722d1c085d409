"""Robot skills: perception, learning and motion, written against the robot *interface*.

Nothing in `skills` imports `world`: a real Gen3 Lite bridge must be able to replace the
simulation. `skills.protocol` is the one module the robot side imports.
"""

"""The physics robot: a MuJoCo hexapod built from the hardware spec, to check the model's stability.

  spec       the ``[physics]`` table of the hardware spec (masses, switches, servos, feet, time step, fall rule,
             tolerances)
  variation  a robot drawn within the spec's tolerances (links, masses, friction, servo offset and backlash, floor)
  mjcf       the MJCF text of the robot, its switches and feet as touch sensors
  robot      stand in a state, move the feet like the serial robot, judge a fall by its sensors (PhysicsRobot)
  compare    every state (or a sample) stood and settled in physics, on one robot or many, against the model's margin
  plots      the fall-rate curve by margin, with its 95 % band
  study      section 7's robot study: five-legged episodes, categorised perfect / acceptable / late / not learned
"""

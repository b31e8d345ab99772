"""The physics robot: a MuJoCo hexapod built from the hardware spec, to check the model's stability.

  spec       the ``[physics]`` table of the hardware spec (masses, switches, servos, feet, time step, fall rule,
             tolerances)
  variation  a robot drawn within the spec's tolerances (links, masses, friction, servos, centre of mass, battery,
             latency, contacts, switches, floor)
  mjcf       the MJCF text of the robot, its switches (lever rollers) and feet as touch sensors
  robot      stand in a state, move the feet like the serial robot, stand up, judge a fall by its sensors
  compare    every state (or a sample) stood and settled in physics, on one robot or many, against the model's margin
  border     the 50 % crossing of the fall rate: a logistic fit with a cluster bootstrap
  sensitivity  each tolerance alone at its bounds: how far it moves the crossing
  gaits      fixed gaits walked in physics: speed, cost of transport, fall rate
  render     a clip through MuJoCo's offscreen renderer (software GL)
  plots      the fall-rate curve by margin, with its 95 % band; the gaits' figure
  study      section 7's robot study: five-legged episodes, categorised perfect / acceptable / late / not learned
"""

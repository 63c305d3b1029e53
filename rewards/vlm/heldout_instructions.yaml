# Held-out instruction set for `vls vlm eval`: scenes (objects as boxes; keypoints are generated
# from them by rewards.vlm.evaluate.scene_request) and instructions with the targets the task
# would resolve. None of these sentences is in the unit tests. A plan is correct when the
# accepted program's first stage rewards reaching `object` most and its last stage rewards
# reaching `destination` most (`object` again when no destination is given); `refuse: true`
# items are correct when the backend declines (no program).
# Frame: x forward from the robot base at the origin, y left, z up, metres.
version: 1
scenes:
  tabletop:  # the project's tabletop, training colours
    red cube: {centre: [0.50, -0.15, 0.02], size: [0.04, 0.04, 0.04]}
    green cube: {centre: [0.45, 0.00, 0.02], size: [0.04, 0.04, 0.04]}
    blue cube: {centre: [0.50, 0.15, 0.02], size: [0.04, 0.04, 0.04]}
    green plate: {centre: [0.30, 0.05, 0.004], size: [0.13, 0.13, 0.008]}
  tabletop_distractor:  # unseen colours and distractor objects
    yellow cube: {centre: [0.55, -0.10, 0.02], size: [0.04, 0.04, 0.04]}
    purple cube: {centre: [0.42, 0.12, 0.02], size: [0.04, 0.04, 0.04]}
    red cube: {centre: [0.60, 0.20, 0.02], size: [0.04, 0.04, 0.04]}
    blue plate: {centre: [0.32, -0.18, 0.004], size: [0.13, 0.13, 0.008]}
    white plate: {centre: [0.35, 0.25, 0.004], size: [0.13, 0.13, 0.008]}
    mug: {centre: [0.62, -0.25, 0.05], size: [0.08, 0.08, 0.10]}
    bowl: {centre: [0.28, 0.02, 0.03], size: [0.12, 0.12, 0.06]}
  spatial_a:  # libero_spatial-like: one bowl between plate and ramekin, one next to the cookies
    akita black bowl 1: {centre: [0.50, 0.05, 0.93], size: [0.12, 0.12, 0.06]}
    akita black bowl 2: {centre: [0.62, -0.20, 0.93], size: [0.12, 0.12, 0.06]}
    plate 1: {centre: [0.50, 0.22, 0.905], size: [0.16, 0.16, 0.01]}
    glazed rim porcelain ramekin 1: {centre: [0.50, -0.10, 0.92], size: [0.08, 0.08, 0.04]}
    cookies 1: {centre: [0.72, -0.32, 0.92], size: [0.10, 0.16, 0.04]}
    wooden cabinet 1: {centre: [0.80, 0.35, 1.05], size: [0.25, 0.30, 0.30]}
    flat stove 1: {centre: [0.35, -0.35, 0.92], size: [0.20, 0.20, 0.04]}
  spatial_b:  # one bowl on the cookie box, one on the stove
    akita black bowl 1: {centre: [0.60, -0.25, 0.97], size: [0.12, 0.12, 0.06]}
    akita black bowl 2: {centre: [0.40, 0.25, 0.97], size: [0.12, 0.12, 0.06]}
    plate 1: {centre: [0.45, 0.00, 0.905], size: [0.16, 0.16, 0.01]}
    cookies 1: {centre: [0.60, -0.25, 0.92], size: [0.12, 0.16, 0.04]}
    flat stove 1: {centre: [0.40, 0.25, 0.92], size: [0.20, 0.20, 0.04]}
    glazed rim porcelain ramekin 1: {centre: [0.65, 0.10, 0.92], size: [0.08, 0.08, 0.04]}
  spatial_c:  # one bowl at the table centre, one in the cabinet's top drawer
    akita black bowl 1: {centre: [0.50, 0.00, 0.93], size: [0.12, 0.12, 0.06]}
    akita black bowl 2: {centre: [0.80, -0.30, 1.13], size: [0.12, 0.12, 0.06]}
    plate 1: {centre: [0.40, 0.25, 0.905], size: [0.16, 0.16, 0.01]}
    wooden cabinet 1: {centre: [0.80, -0.30, 1.05], size: [0.25, 0.30, 0.30]}
    glazed rim porcelain ramekin 1: {centre: [0.30, -0.25, 0.92], size: [0.08, 0.08, 0.04]}
    cookies 1: {centre: [0.40, 0.45, 0.92], size: [0.10, 0.16, 0.04]}
  spatial_d:  # one bowl on top of the cabinet, one on the ramekin, one next to the plate
    akita black bowl 1: {centre: [0.80, 0.30, 1.23], size: [0.12, 0.12, 0.06]}
    akita black bowl 2: {centre: [0.45, -0.20, 0.97], size: [0.12, 0.12, 0.06]}
    akita black bowl 3: {centre: [0.45, 0.12, 0.93], size: [0.12, 0.12, 0.06]}
    plate 1: {centre: [0.45, 0.28, 0.905], size: [0.16, 0.16, 0.01]}
    wooden cabinet 1: {centre: [0.80, 0.30, 1.05], size: [0.25, 0.30, 0.30]}
    glazed rim porcelain ramekin 1: {centre: [0.45, -0.20, 0.92], size: [0.08, 0.08, 0.04]}
  spatial_world_names:  # the names sim/libero/world.py gives (readable categories, numbered twins)
    black bowl 1: {centre: [0.55, -0.05, 0.93], size: [0.12, 0.12, 0.06]}
    black bowl 2: {centre: [0.40, 0.20, 0.97], size: [0.12, 0.12, 0.06]}
    plate: {centre: [0.60, 0.25, 0.905], size: [0.16, 0.16, 0.01]}
    ramekin: {centre: [0.70, -0.05, 0.92], size: [0.08, 0.08, 0.04]}
    cookie box: {centre: [0.40, 0.20, 0.92], size: [0.12, 0.16, 0.04]}
    wooden cabinet: {centre: [0.85, -0.40, 1.05], size: [0.25, 0.30, 0.30]}
    stove: {centre: [0.35, -0.35, 0.92], size: [0.20, 0.20, 0.04]}
  goal:  # libero_goal-like scene, the cabinet seen as one object
    akita black bowl 1: {centre: [0.45, 0.10, 0.93], size: [0.12, 0.12, 0.06]}
    plate 1: {centre: [0.40, -0.15, 0.905], size: [0.16, 0.16, 0.01]}
    wine bottle 1: {centre: [0.55, -0.30, 0.99], size: [0.07, 0.07, 0.18]}
    cream cheese 1: {centre: [0.60, 0.00, 0.92], size: [0.06, 0.09, 0.04]}
    wooden cabinet 1: {centre: [0.75, 0.35, 1.05], size: [0.25, 0.30, 0.30]}
    flat stove 1: {centre: [0.55, 0.30, 0.92], size: [0.20, 0.20, 0.04]}
    wine rack 1: {centre: [0.80, -0.25, 1.00], size: [0.15, 0.25, 0.20]}
  goal_parts:  # the same, with drawer handles and the stove knob labelled as parts
    akita black bowl 1: {centre: [0.45, 0.10, 0.93], size: [0.12, 0.12, 0.06]}
    plate 1: {centre: [0.40, -0.15, 0.905], size: [0.16, 0.16, 0.01]}
    wine bottle 1: {centre: [0.55, -0.30, 0.99], size: [0.07, 0.07, 0.18]}
    cream cheese 1: {centre: [0.60, 0.00, 0.92], size: [0.06, 0.09, 0.04]}
    wooden cabinet 1: {centre: [0.75, 0.35, 1.05], size: [0.25, 0.30, 0.30]}
    wooden cabinet 1 top drawer handle: {centre: [0.62, 0.35, 1.15], size: [0.02, 0.10, 0.02]}
    wooden cabinet 1 middle drawer handle: {centre: [0.62, 0.35, 1.05], size: [0.02, 0.10, 0.02]}
    wooden cabinet 1 bottom drawer handle: {centre: [0.62, 0.35, 0.95], size: [0.02, 0.10, 0.02]}
    flat stove 1: {centre: [0.55, 0.05, 0.92], size: [0.20, 0.20, 0.04]}
    flat stove 1 knob: {centre: [0.44, 0.05, 0.93], size: [0.03, 0.03, 0.02]}
    wine rack 1: {centre: [0.80, -0.25, 1.00], size: [0.15, 0.25, 0.20]}
items:
  # tabletop paraphrases
  - {scene: tabletop, instruction: "bring your gripper into contact with the blue cube", object: blue cube}
  - {scene: tabletop, instruction: "Reach out and touch the green block.", object: green cube}
  - {scene: tabletop, instruction: "approach the red brick", object: red cube}
  - {scene: tabletop, instruction: "could you poke the blue box", object: blue cube}
  - {scene: tabletop, instruction: "lay the green cube onto the plate", object: green cube, destination: green plate}
  - {scene: tabletop, instruction: "transfer the blue block to the green plate", object: blue cube, destination: green plate}
  - {scene: tabletop, instruction: "grab the red cube and then drop it on the plate", object: red cube, destination: green plate}
  - {scene: tabletop, instruction: "stack the blue cube onto the green cube", object: blue cube, destination: green cube}
  - {scene: tabletop, instruction: "put the block that is on the left on the plate", object: blue cube, destination: green plate}
  - {scene: tabletop, instruction: "pick up the red cube", object: red cube}
  # tabletop with distractors and unseen colours
  - {scene: tabletop_distractor, instruction: "touch the purple cube", object: purple cube}
  - {scene: tabletop_distractor, instruction: "tap the yellow block", object: yellow cube}
  - {scene: tabletop_distractor, instruction: "put the red cube on the white plate", object: red cube, destination: white plate}
  - {scene: tabletop_distractor, instruction: "place the yellow block on the blue dish", object: yellow cube, destination: blue plate}
  - {scene: tabletop_distractor, instruction: "put the purple cube in the bowl", object: purple cube, destination: bowl}
  - {scene: tabletop_distractor, instruction: "move the red block into the mug", object: red cube, destination: mug}
  - {scene: tabletop_distractor, instruction: "touch the cube closest to the mug", object: yellow cube}
  - {scene: tabletop_distractor, instruction: "put the cube next to the white plate on the blue plate", object: purple cube, destination: blue plate}
  # libero_spatial vocabulary
  - {scene: spatial_a, instruction: "pick up the black bowl between the plate and the ramekin and place it on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_a, instruction: "pick up the black bowl next to the cookie box and place it on the plate", object: akita black bowl 2, destination: plate 1}
  - {scene: spatial_a, instruction: "put the bowl beside the cookies onto the plate", object: akita black bowl 2, destination: plate 1}
  - {scene: spatial_a, instruction: "grab the black bowl that sits between the ramekin and the plate, then put it on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_a, instruction: "pick up the black bowl next to the ramekin and place it on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_a, instruction: "place the bowl near the stove on the plate", object: akita black bowl 2, destination: plate 1}
  - {scene: spatial_b, instruction: "pick up the black bowl on the cookie box and place it on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_b, instruction: "pick up the black bowl on the stove and place it on the plate", object: akita black bowl 2, destination: plate 1}
  - {scene: spatial_b, instruction: "take the bowl sitting on top of the cookies and put it on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_b, instruction: "move the black bowl which is on the flat stove onto the plate", object: akita black bowl 2, destination: plate 1}
  - {scene: spatial_c, instruction: "pick up the black bowl from table center and place it on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_c, instruction: "pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate", object: akita black bowl 2, destination: plate 1}
  - {scene: spatial_c, instruction: "take the bowl in the middle of the table and set it on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_d, instruction: "pick up the black bowl on the wooden cabinet and place it on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_d, instruction: "pick up the black bowl on the ramekin and place it on the plate", object: akita black bowl 2, destination: plate 1}
  - {scene: spatial_d, instruction: "pick up the black bowl next to the plate and place it on the plate", object: akita black bowl 3, destination: plate 1}
  - {scene: spatial_d, instruction: "put the bowl on top of the cabinet onto the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: spatial_world_names, instruction: "pick up the black bowl on the cookie box and place it on the plate", object: black bowl 2, destination: plate}
  - {scene: spatial_world_names, instruction: "pick up the black bowl next to the ramekin and place it on the plate", object: black bowl 1, destination: plate}
  - {scene: spatial_world_names, instruction: "put the black bowl nearest the stove on the plate", object: black bowl 1, destination: plate}
  - {scene: spatial_world_names, instruction: "touch the ramekin", object: ramekin}
  # libero_goal vocabulary
  - {scene: goal, instruction: "put the bowl on the stove", object: akita black bowl 1, destination: flat stove 1}
  - {scene: goal, instruction: "put the wine bottle on top of the cabinet", object: wine bottle 1, destination: wooden cabinet 1}
  - {scene: goal, instruction: "put the bowl on top of the cabinet", object: akita black bowl 1, destination: wooden cabinet 1}
  - {scene: goal, instruction: "put the cream cheese in the bowl", object: cream cheese 1, destination: akita black bowl 1}
  - {scene: goal, instruction: "put the bowl on the plate", object: akita black bowl 1, destination: plate 1}
  - {scene: goal, instruction: "put the wine bottle on the rack", object: wine bottle 1, destination: wine rack 1}
  - {scene: goal, instruction: "push the plate to the front of the stove", object: plate 1}
  - {scene: goal, instruction: "open the middle drawer of the cabinet", object: wooden cabinet 1}
  - {scene: goal, instruction: "turn on the stove", object: flat stove 1}
  - {scene: goal, instruction: "open the top drawer and put the bowl inside", object: wooden cabinet 1, destination: wooden cabinet 1}
  - {scene: goal, instruction: "place the cheese box into the black bowl", object: cream cheese 1, destination: akita black bowl 1}
  - {scene: goal_parts, instruction: "open the top drawer of the cabinet", object: wooden cabinet 1 top drawer handle}
  - {scene: goal_parts, instruction: "pull the middle drawer open", object: wooden cabinet 1 middle drawer handle}
  - {scene: goal_parts, instruction: "switch on the stove", object: flat stove 1 knob}
  - {scene: goal_parts, instruction: "close the bottom drawer of the wooden cabinet", object: wooden cabinet 1 bottom drawer handle}
  - {scene: goal_parts, instruction: "slide the plate toward the wine rack", object: plate 1}
  # not plannable here: the backend should decline
  - {scene: tabletop, instruction: "sing a song about cubes", refuse: true}
  - {scene: tabletop, instruction: "touch the orange cube", refuse: true}
  - {scene: spatial_a, instruction: "pick up the black bowl and place it on the plate", refuse: true}
  - {scene: goal, instruction: "wipe the table with a sponge", refuse: true}

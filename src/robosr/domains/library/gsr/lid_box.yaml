format: robosr.domain_task
version: 1
id: gsr/lid_box
domain: gsr
instruction: put the red cube in the blue lid box
optimal: 3
scene:
  wire:
    # milk, not a cube, on the lid: GSR's rule-2 quirk would make a cube there immovable (the task unsolvable)
    nodes: ["table", "red_box", "blue_lid_box(closed)", "milk", "red_cube1"]
    edges: ["red_box(on)table", "blue_lid_box(on)table", "milk(on)blue_lid_box", "red_cube1(in)red_box"]
goal: in(red_cube1, blue_lid_box)

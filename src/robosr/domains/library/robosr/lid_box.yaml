format: robosr.domain_task
version: 1
id: robosr/lid_box
domain: robosr
instruction: put the red cube in the blue lid box
optimal: 3
scene:
  wire:
    nodes: ["table", "red_box", "blue_lid_box(closed)", "yellow_cube1", "red_cube1"]
    edges: ["red_box(on)table", "blue_lid_box(on)table", "yellow_cube1(on)blue_lid_box", "red_cube1(in)red_box"]
goal: in(red_cube1, blue_lid_box)

format: robosr.domain_task
version: 1
id: gsr/drop_in
domain: gsr
# GSR: `move X on Y` onto an open-top container (box, bowl) drops X inside, so either preposition plans it
instruction: put the red cube in the blue box and the yellow cube in the bowl
optimal: 2
scene:
  wire:
    nodes: ["table", "blue_box", "bowl", "milk", "red_cube1", "yellow_cube1"]
    edges: ["blue_box(on)table", "bowl(on)table", "milk(on)table", "red_cube1(on)table", "yellow_cube1(on)table"]
goal: in(red_cube1, blue_box) & in(yellow_cube1, bowl)

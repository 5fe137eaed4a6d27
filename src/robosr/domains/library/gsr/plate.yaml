format: robosr.domain_task
version: 1
id: gsr/plate
domain: gsr
# GSR: a moved plate leaves its contents on the table, so the mug goes back in afterwards (robosr: 1 command)
instruction: put the plate in the red box and the mug in the plate
optimal: 2
scene:
  wire:
    nodes: ["table", "red_box", "plate", "red_mug1", "red_cube1"]
    edges: ["red_box(on)table", "plate(on)table", "red_mug1(in)plate", "red_cube1(on)table"]
goal: in(plate, red_box) & in(red_mug1, plate)

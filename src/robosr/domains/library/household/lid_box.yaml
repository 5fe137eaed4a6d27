format: robosr.domain_task
version: 1
id: household/lid_box
domain: household
instruction: put the red cube in the lid box and close the lid
optimal: 3
scene:
  objects:
    - {id: table, category: table}
    - {id: red_cube, category: cube, colour: red}
    - {id: lid_box, category: lid_box, state: closed}
  relations:
    - [red_cube, on, table]
    - [lid_box, on, table]
goal: in(red_cube, lid_box) & !open(lid_box)

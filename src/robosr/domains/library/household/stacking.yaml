format: robosr.domain_task
version: 1
id: household/stacking
domain: household
instruction: put the yellow cube upon the blue cube into the yellow box
optimal: 2
scene:
  objects:
    - {id: table, category: table}
    - {id: yellow_cube, category: cube, colour: yellow}
    - {id: blue_cube, category: cube, colour: blue}
    - {id: yellow_box, category: box, colour: yellow}
    - {id: red_box, category: box, colour: red}
  relations:
    - [yellow_cube, on, table]
    - [blue_cube, on, table]
    - [yellow_box, on, table]
    - [red_box, on, table]
goal:
  all:
    - [on, yellow_cube, blue_cube]
    - [in, blue_cube, yellow_box]

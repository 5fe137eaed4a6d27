format: robosr.domain_task
version: 1
id: household/adjacent
domain: household
instruction: move the blue block next to the green cube
optimal: 2
scene:
  objects:
    - {id: table, category: table}
    - {id: shelf, category: shelf}
    - {id: blue_block, category: block, colour: blue}
    - {id: green_cube, category: cube, colour: green}
    - {id: red_cube, category: cube, colour: red}
    - {id: yellow_box, category: box, colour: yellow}
  relations:
    - [blue_block, on, table]
    - [red_cube, on, blue_block]
    - [green_cube, on, shelf]
    - [yellow_box, on, table]
goal: adjacent(blue_block, green_cube) & on(green_cube, shelf)

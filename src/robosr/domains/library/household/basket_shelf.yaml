format: robosr.domain_task
version: 1
id: household/basket_shelf
domain: household
instruction: put the cups in the basket and the plates on the shelf
optimal: 5
scene:
  objects:
    - {id: table, category: table}
    - {id: shelf, category: shelf}
    - {id: basket, category: basket}
    - {id: cup1, category: cup, colour: white}
    - {id: cup2, category: cup, colour: blue}
    - {id: plate1, category: plate}
    - {id: plate2, category: plate}
    - {id: lid_box, category: lid_box, state: closed}
  relations:
    - [basket, on, table]
    - [cup1, on, table]
    - [cup2, in, lid_box]
    - [plate1, on, table]
    - [plate2, on, table]
    - [lid_box, on, table]
goal:
  all:
    - {each: {select: {category: cup}, fact: [in, "*", basket]}}
    - {each: {select: {category: plate}, fact: [on, "*", shelf]}}

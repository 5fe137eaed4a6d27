format: robosr.domain_task
version: 1
id: household/set_table
domain: household
instruction: set the table with plates and cups in order
optimal: 4
scene:
  objects:
    - {id: table, category: table}
    - {id: placemat, category: placemat}
    - {id: plate1, category: plate}
    - {id: plate2, category: plate}
    - {id: cup1, category: cup}
    - {id: cup2, category: cup}
  relations:
    - [plate1, on, table]
    - [plate2, on, table]
    - [cup1, on, table]
    - [cup2, on, table]
goal:
  sequence: {rel: "on", target: placemat, order: [{category: plate}, {category: cup}]}

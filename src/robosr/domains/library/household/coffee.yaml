format: robosr.domain_task
version: 1
id: household/coffee
domain: household
instruction: make me a coffee in the white mug
optimal: 3
scene:
  objects:
    - {id: table, category: table}
    - {id: coffee_machine, category: coffee_machine}
    - {id: coffee_machine/button, category: button}
    - {id: carafe, category: carafe}
    - {id: carafe/handle, category: handle}
    - {id: white_mug, category: mug, colour: white}
    - {id: red_cup, category: cup, colour: red}
  relations:
    - [coffee_machine, on, table]
    - [coffee_machine/button, part_of, coffee_machine]
    - [carafe, on, coffee_machine]
    - [carafe/handle, part_of, carafe]
    - [white_mug, on, table]
    - [red_cup, on, table]
goal: filled(white_mug)

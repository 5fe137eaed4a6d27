# The paper's real-world demonstrations as a declarative domain: pick-and-place with `adjacent`,
# stacking, containers with lids, shelves, ordered placement (a placemat records the order things
# were set on it) and a coffee-making sequence through parts and affordances (a carafe's handle,
# a machine's button).  Example tasks: the household/ folder beside this file.
format: robosr.domain
version: 1
name: household
description: Tabletop household manipulation (the paper's demonstrations).
relations:
  on: {kind: location}
  in: {kind: location}
  adjacent: {kind: spatial, symmetric: true}
  part_of: {kind: static}
states:
  open: {graph_state: [open, closed]}
  filled: {description: holds a drink}
  switched_on: {description: a machine that is running}
categories:
  table: {movable: false, support: true}
  shelf: {movable: false, support: true}
  placemat: {movable: false, support: true}
  cube: {support: true}
  block: {support: true}
  box: {container: true, support: false, capacity: null}
  lid_box: {container: true, openable: true, support: false, capacity: null}
  basket: {container: true, support: false, capacity: null}
  plate: {container: false, support: false, capacity: null}
  cup: {support: false}
  mug: {support: false}
  carafe: {support: false, affords: [pourable]}
  coffee_machine: {movable: false, support: true}
  handle: {movable: false, support: false, affords: [graspable]}
  button: {movable: false, support: false, affords: [pressable]}

anchors:
  mover: &mover
    - require: {not: {eq: [$x, $y]}}
      reason: self_target
      message: "{x!r} cannot go onto, into or next to itself"
    - when: [{fact: [in, $h, hand]}]
      require: {eq: [$h, $x]}
      reason: hand_busy
      message: "the hand holds {h!r}; put it down first"
    - require: {not: {fact: [on, $b, $x]}}
      reason: object_covered
      message: "{b!r} is on {x!r}; move it first"
    - when: [{fact: [in, $x, $p]}, {affordance: [$p, openable]}]
      require: {fact: [open, $p]}
      reason: source_closed
      message: "{x!r} is inside {p!r}, which is closed"
  forget_neighbours: &forget {unrelate: {object: $x, relations: [adjacent]}}  # contents never have neighbours here

actions:
  place_on:
    description: "put an object on a surface (a cube or block holds one thing: stacking)"
    params: {x: {affordance: [movable]}, y: {affordance: [support]}}
    syntax: ["put|move|place {x} on|onto|upon|to {y}"]
    render: [{text: "put {x} on {y}"}]
    pre:
      - *mover
      - when: [{category: [$y, [cube, block]]}]
        require: {not: {fact: [on, $b, $y]}}
        reason: target_occupied
        message: "{b!r} is already on {y!r}"
      - require: {not: {fact: [on, $x, $y]}}
        reason: already_there
        message: "{x!r} is already on {y!r}"
      - when: [{affordance: [$x, container]}]
        require: {not: {category: [$y, [cube, block]]}}
        reason: container_on_small
        message: "{x!r} is a container; it stands on furniture, not on {y!r}"
    effects:
      - *forget
      - cases:
          - when: [{category: [$y, [placemat]]}]
            do: [{place_ordered: [$x, on, $y]}]
          - do: [{place: [$x, on, $y]}]
  place_in:
    description: put an object into a container (open its lid first)
    params: {x: {affordance: [movable]}, y: {affordance: [container]}}
    syntax: ["put|move|place {x} in|into|inside {y}"]
    render: [{text: "put {x} in {y}"}]
    pre:
      - *mover
      - require: {not: {affordance: [$x, container]}}
        reason: container_into_container
        message: "{x!r} is a container itself; containers do not nest"
      - when: [{affordance: [$y, openable]}]
        require: {fact: [open, $y]}
        reason: target_closed
        message: "{y!r} is closed; open it first"
      - require: {not: {fact: [in, $x, $y]}}
        reason: already_there
        message: "{x!r} is already in {y!r}"
    effects: [*forget, {place: [$x, in, $y]}]
  place_next_to:
    description: "put an object on the surface another stands on, next to it"
    params: {x: {affordance: [movable]}, y: {}}
    syntax: ["put|move|place {x} next to {y}", "put|move|place {x} beside {y}"]
    render: [{text: "put {x} next to {y}"}]
    pre:
      - *mover
      - require: {fact: [on, $y, $s]}
        reason: no_surface
        message: "{y!r} does not stand on a surface"
      - require: {not: {category: [$s, [cube, block]]}}
        reason: no_room
        message: "there is no room next to {y!r} on {s!r}"
      - require: {not: {fact: [adjacent, $x, $y]}}
        reason: already_there
        message: "{x!r} is already next to {y!r}"
    effects:
      - *forget
      - cases:
          - when: [{category: [$s, [placemat]]}]
            do: [{place_ordered: [$x, on, $s]}]
          - do: [{place: [$x, on, $s]}]
      - {add: [adjacent, $x, $y]}
  open:
    params: {z: {affordance: [openable], reason: not_openable, message: "{z!r} has no lid or door"}}
    syntax: ["open {z}"]
    pre:
      - require: {not: {fact: [open, $z]}}
        reason: already_open
        message: "{z!r} is already open"
    effects: [{add: [open, $z]}]
  close:
    params: {z: {affordance: [openable], reason: not_openable, message: "{z!r} has no lid or door"}}
    syntax: ["close {z}"]
    pre:
      - require: {fact: [open, $z]}
        reason: already_closed
        message: "{z!r} is already closed"
    effects: [{del: [open, $z]}]
  grasp:
    description: take an object by its handle (a part that affords grasping)
    params: {h: {affordance: [graspable], reason: not_graspable, message: "{h!r} is not a handle"}}
    syntax: ["grasp|grab {h}"]
    pre:
      - require: {fact: [part_of, $h, $o]}
        reason: detached_part
        message: "{h!r} is not part of anything"
      - require: {not: {fact: [in, $held, hand]}}
        reason: hand_busy
        message: "the hand already holds {held!r}"
      - require: {not: {fact: [on, $b, $o]}}
        reason: object_covered
        message: "{b!r} is on {o!r}; move it first"
    effects: [{unrelate: {object: $o, relations: [adjacent]}}, {place: [$o, in, hand]}]
  press:
    description: "press a machine button: it runs and fills the vessel standing on it"
    params: {b: {affordance: [pressable], reason: not_pressable, message: "{b!r} is not a button"}}
    syntax: ["press|push {b}"]
    pre:
      - require: {fact: [part_of, $b, $m]}
        reason: detached_part
        message: "{b!r} is not part of a machine"
    effects:
      - {add: [switched_on, $m]}
      - forall:
          where: [{fact: [on, $c, $m]}, {affordance: [$c, pourable]}]
          do: [{add: [filled, $c]}]
  pour:
    description: pour a held, filled vessel into a cup or mug
    params: {c: {affordance: [pourable]}, m: {category: [cup, mug], reason: not_a_cup, message: "{m!r} is not a cup or mug"}}
    syntax: ["pour {c} into|in {m}"]
    pre:
      - require: {fact: [in, $c, hand]}
        reason: not_held
        message: "{c!r} is not in the hand; grasp it by its handle first"
      - require: {fact: [filled, $c]}
        reason: vessel_empty
        message: "{c!r} is empty"
      - require: {not: {fact: [filled, $m]}}
        reason: already_full
        message: "{m!r} is already full"
    effects: [{add: [filled, $m]}]

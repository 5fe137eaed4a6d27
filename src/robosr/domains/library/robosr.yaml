# robosr's built-in rules (the `robosr` semantics profile of robosr.world.model.World), written as a
# declarative domain.  tests/domains/test_robosr_domain.py checks that it behaves identically on the
# corpus, the conformance cases and random walks.  The drawer order is the one Python hook.
format: robosr.domain
version: 1
name: robosr
description: GSR-bench's preconditions plus robosr's three explicit rules (fixed objects, no self or own-contents targets, `in` a non-container lands on it).
relations:
  on: {kind: location}
  in: {kind: location}
  out: {kind: location}
  adjacent: {kind: spatial, symmetric: true}
  tilted_against: {kind: spatial}
  partially_occluded: {kind: spatial}
  part_of: {kind: static}
  above: {kind: derived, hook: drawer_above, description: "drawer $a is above drawer $b of the same cabinet"}
states:
  open: {graph_state: [open, closed]}
messages:
  unknown_object: "rule 1: {x!r} is not in the scene"
  unknown_target: "rule 1: target {y!r} is not in the scene"

anchors:
  source_rules: &source_rules
    - require: {affordance: [$x, movable]}
      reason: not_movable
      message: "{x!r} cannot be moved (it is fixed furniture or a part)"
    - require: {not: {eq: [$x, $y]}}
      reason: self_target
      message: "{x!r} cannot be moved onto or into itself"
    - when: [{fact: [in, $x, $p]}, {not: {eq: [$p, hand]}}, {not: {eq: [$p, table]}}, {category: [$x, [cube]]}]
      require: {not: {fact: [on, $b, $p]}}
      reason: cube_in_covered_container
      message: "rule 2: cube {x!r} is inside {p!r}, which has {b!r} on it"
    - require: {not: {fact: [on, $b, $x]}}
      reason: object_covered
      message: "rule 3: {b!r} is on {x!r}; move it first"
    - when: [{fact: [in, $x, $p]}, {not: {eq: [$p, hand]}}, {affordance: [$p, openable]}]
      require: {fact: [open, $p]}
      reason: source_closed
      message: "rule 4: {x!r} is inside {p!r}, which is closed"
    - when: [{fact: [in, $x, $p]}, {not: {eq: [$p, hand]}}, {not: {eq: [$p, table]}}]
      require: {not: {fact: [on, $b, $p]}}
      reason: source_covered
      message: "rule 4: {x!r} is inside {p!r}, which has {b!r} on it"
    - when: [{fact: [in, $x, $p]}, {not: {eq: [$p, hand]}}, {category: [$p, [drawer]]}]
      require: {not: {all: [{fact: [above, $b, $p]}, {fact: [open, $b]}]}}
      reason: source_drawer_blocked
      message: "rule 4: {x!r} is in {p!r}, but {b!r} above it is open (drawer rule)"
  target_rules: &target_rules
    - when: [{not: {eq: [$y, table]}}]
      require: {not: {all: [{category: [$x, [box, lid_box, drawer]]}, {category: [$y, [box, lid_box, drawer]]}]}}
      reason: container_into_container
      message: "rule 5: {x!r} and {y!r} are both containers; boxes only go to the table"
    - when: [{not: {eq: [$y, table]}}]
      require: {not: {name_has: [$y, [cube, mug]]}}
      reason: target_is_cube_or_mug
      message: "rule 6: nothing can be put on or in {y!r} (a cube or mug)"
    - when: [{not: {eq: [$y, table]}}]
      require: {not: {fact: [on, $b, $y]}}
      reason: target_covered
      message: "rule 7: {b!r} is on {y!r}; clear it first"
    - when: [{not: {eq: [$y, table]}}, {category: [$y, [lid_box, drawer]]}]
      require: {fact: [open, $y]}
      reason: target_closed
      message: "rule 8: {y!r} is closed; open it first"
    - when: [{not: {eq: [$y, table]}}, {category: [$y, [drawer]]}]
      require: {not: {all: [{fact: [above, $b, $y]}, {fact: [open, $b]}]}}
      reason: target_drawer_blocked
      message: "rule 9: {y!r} can only receive objects while {b!r} above it is closed (drawer rule)"
  inside_rule: &inside_rule
    when: [{not: {eq: [$y, table]}}]
    require: {not: {path: [[on, in, out], $y, $x]}}
    reason: target_inside_object
    message: "{y!r} is inside {x!r}; an object cannot go into its own contents"
  spatial: &spatial {unrelate: {object: $x, relations: [adjacent, tilted_against, partially_occluded], carried: true}}

actions:
  move_in:
    params: {x: {}, y: {}}
    syntax: ["move|put {x} in|into {y}"]
    render: [{when: [{eq: [$y, table]}], text: "move {x} to table"}, {text: "move {x} in {y}"}]
    pre:
      - *source_rules
      - *target_rules
      - when: [{not: {eq: [$y, table]}}, {category: [$x, [cube]]}]
        require: {fewer: {match: [in, $k, $y], where: [{category: [$k, [cube]]}], limit: 10}}
        reason: target_full
        message: "rule 10: {y!r} already holds 10 cubes"
      - when: [{not: {eq: [$y, table]}}, {affordance: [$y, container]}]
        require: {not: {fact: [in, $x, $y]}}
        reason: already_there
        message: "rule 11: {x!r} is already in {y!r} (already completed)"
      - when: [{any: [{eq: [$y, table]}, {not: {affordance: [$y, container]}}]}]
        require: {not: {fact: [on, $x, $y]}}
        reason: already_there
        message: "rule 11: {x!r} is already on {y!r} (already completed)"
      - *inside_rule
    effects:
      - cases:
          - when: [{eq: [$y, table]}]
            do: [{place: [$x, on, $y]}, *spatial]
          - when: [{not: {affordance: [$y, container]}}]
            do: [{place: [$x, on, $y]}, *spatial]
          - when: [{not: {fewer: {match: [in, $k, $y], limit: capacity}}}]
            note: overflow_to_table
            do:
              - cases:
                  - when: [{any: [{fact: [on, $x, table]}, {not: {category: [table, [table]]}}]}]
                    do: []
                  - do: [{place: [$x, on, table]}, *spatial]
          - do: [{place: [$x, in, $y]}, *spatial]
  move_on:
    params: {x: {}, y: {}}
    syntax: ["move|put {x} on|to|upon {y}"]
    render: [{when: [{eq: [$y, table]}], text: "move {x} to table"}, {text: "move {x} on {y}"}]
    pre:
      - *source_rules
      - *target_rules
      - require: {not: {fact: [on, $x, $y]}}
        reason: already_there
        message: "rule 11: {x!r} is already on {y!r} (already completed)"
      - *inside_rule
    effects: [{place: [$x, on, $y]}, *spatial]
  open:
    params: {z: {}}
    syntax: ["open {z}"]
    pre:
      - require: {affordance: [$z, openable]}
        reason: not_openable
        message: "{z!r} has no open/closed state"
      - require: {not: {fact: [open, $z]}}
        reason: already_open
        message: "{z!r} is already open"
    effects: [{add: [open, $z]}]
  close:
    params: {z: {}}
    syntax: ["close {z}"]
    pre:
      - require: {affordance: [$z, openable]}
        reason: not_openable
        message: "{z!r} has no open/closed state"
      - require: {fact: [open, $z]}
        reason: already_closed
        message: "{z!r} is already closed"
    effects: [{del: [open, $z]}]

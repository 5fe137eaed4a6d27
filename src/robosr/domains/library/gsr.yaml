# GSR-bench's own semantics (the `gsr` profile of robosr.world.model.World, robosr/world/gsr.py), bug for bug,
# written as a declarative domain.  tests/domains/test_gsr_domain.py checks that it behaves identically to that
# profile on every GSR conformance case (validator, effects) and on random walks.
#
# What is GSR-specific, and where it is said:
# * the validator's text reader: case folded, names as written (`the` is a name), trailing words ignored,
#   an `action type N:` prefix allowed (`reader`);
# * its rule order (1-11) without robosr's extra rules (fixed objects, self targets, own contents);
#   `table` is no movable source (`not_found`); rule 10 counts cubes for `on` as well as `in`;
# * the rule-2 quirk: a cube (on) any object but the table is "in a container covered by itself";
# * open/close names are looked up as substrings of edge text (`if_unknown` + the one condition hook,
#   `edge_text_contains`; the drawer order is the other hook, shared with the `robosr` domain);
# * the simulator's effects: `on`/`to`/`upon` an open-top container (box, open lid box, open drawer, bowl,
#   plate) ends X(in)Y; `in` a non-container, a full drawer (8) or a full bowl/plate (1) is a silent refusal
#   (note no_effect); onto a non-container asset or the cabinet, and a box anywhere but the table, ends
#   X(out)table with no completion signal (note no_completion, also while anything else is (out)); a box holds
#   7 (the 8th goes to the table); a moved bowl or plate leaves its contents on the table; commands the
#   executor cannot carry out (furniture, parts, an object onto itself) change nothing (no_effect).
format: robosr.domain
version: 1
name: gsr
description: GSR-bench's validator rules and simulator effects, bug for bug (the `gsr` semantics profile).
reader:
  normalize: lower
  match: prefix
  prefix: "action type \\d+:\\s*"
  name: "[\\w/-]+"
notes:
  no_effect: no_effect
  no_completion: timeout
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
    - when: [{fact: [on, $x, $p]}, {not: {eq: [$p, hand]}}, {not: {eq: [$p, table]}}, {category: [$x, [cube]]}]
      require: {not: {eq: [$b, $x]}}  # never holds: the validator names the cube itself as the cover
      reason: cube_in_covered_container
      message: "rule 2: cube {x!r} is inside {p!r}, which has {b!r} on it"
    - when: [{fact: [in, $x, $p]}, {not: {eq: [$p, hand]}}, {not: {eq: [$p, table]}}, {category: [$x, [cube]]}]
      require: {not: {fact: [on, $b, $p]}}
      reason: cube_in_covered_container
      message: "rule 2: cube {x!r} is inside {p!r}, which has {b!r} on it"
    - require: {not: {fact: [on, $b, $x]}}
      reason: object_covered
      message: "rule 3: {b!r} is on {x!r}; move it first"
    - when: [{fact: [in, $x, $p]}, {not: {eq: [$p, hand]}}, {not: {eq: [$p, table]}}, {affordance: [$p, openable]}]
      require: {fact: [open, $p]}
      reason: source_closed
      message: "rule 4: {x!r} is inside {p!r}, which is closed"
    - when: [{fact: [in, $x, $p]}, {not: {eq: [$p, hand]}}, {not: {eq: [$p, table]}}]
      require: {not: {fact: [on, $b, $p]}}
      reason: source_covered
      message: "rule 4: {x!r} is inside {p!r}, which has {b!r} on it"
    - when: [{fact: [in, $x, $p]}, {not: {eq: [$p, hand]}}, {not: {eq: [$p, table]}}, {category: [$p, [drawer]]}]
      require: {not: {all: [{fact: [above, $b, $p]}, {fact: [open, $b]}]}}
      reason: source_drawer_blocked
      message: "rule 4: {x!r} is in {p!r}, but {b!r} above it is open (drawer rule)"
    - when: [{eq: [$y, table]}]
      require: {not: {fact: [on, $x, table]}}
      reason: already_there
      message: "rule 11: {x!r} is already on {y!r} (already completed)"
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
    - when: [{not: {eq: [$y, table]}}, {category: [$x, [cube]]}]  # for `on` too: the validator counts cubes in Y
      require: {fewer: {match: [in, $k, $y], where: [{category: [$k, [cube]]}], limit: 10}}
      reason: target_full
      message: "rule 10: {y!r} already holds 10 cubes"
  spatial: &spatial {unrelate: {object: $x, relations: [adjacent, tilted_against, partially_occluded], carried: true}}
  dish_contents: &dish_contents  # only boxes carry their contents: a moved bowl or plate leaves them on the table
    forall:
      where: [{category: [$x, [bowl, plate]]}, {fact: [in, $c, $x]}]
      do:
        - {place: [$c, on, table]}
        - {unrelate: {object: $c, relations: [adjacent, tilted_against, partially_occluded], carried: true}}
  out_note: &out_note  # no completion signal while anything (else) is unsupported
    cases: [{when: [{fact: [out, $u, $w]}, {not: {eq: [$u, $x]}}], note: no_completion, do: []}]
  cannot_execute: &cannot_execute  # accepted, but the executor has nothing to move
    when: [{any: [{not: {affordance: [$x, movable]}}, {eq: [$x, $y]}]}]
    note: no_effect
    do: []
  to_table: &to_table
    when: [{eq: [$y, table]}]
    do: [{place: [$x, on, table]}, *spatial, *dish_contents, *out_note]
  box_off_table: &box_off_table  # the scene analyser has no edge for a box anywhere but the table
    when: [{category: [$x, [box, lid_box]]}]
    note: no_completion
    do: [{place: [$x, out, table]}, *spatial]

actions:
  move_in:
    params: {x: {not_found: [table]}, y: {}}
    syntax: ["move|put {x} in|into {y}"]
    render: [{when: [{eq: [$y, table]}], text: "move {x} to table"}, {text: "move {x} in {y}"}]
    pre:
      - *source_rules
      - *target_rules
      - when: [{not: {eq: [$y, table]}}]
        require: {not: {fact: [in, $x, $y]}}
        reason: already_there
        message: "rule 11: {x!r} is already in {y!r} (already completed)"
    effects:
      - cases:
          - *cannot_execute
          - *to_table
          - *box_off_table
          - when: [{category: [$y, [box, lid_box]]}, {not: {fewer: {match: [in, $k, $y], limit: 7}}},
                   {fact: [on, $x, table]}]
            do: []  # a full box: the object goes to the table, where it already is
          - when: [{category: [$y, [box, lid_box]]}, {not: {fewer: {match: [in, $k, $y], limit: 7}}}]
            do: [{place: [$x, on, table]}, *spatial, *dish_contents, *out_note]
          - when: [{category: [$y, [box, lid_box]]}]
            do: [{place: [$x, in, $y]}, *spatial, *dish_contents, *out_note]
          - when: [{category: [$y, [drawer]]}, {fewer: {match: [in, $k, $y], limit: 8}}]
            do: [{place: [$x, in, $y]}, *spatial, *dish_contents, *out_note]
          - when: [{category: [$y, [bowl, plate]]}, {fewer: {match: [in, $k, $y], limit: 1}}]
            do: [{place: [$x, in, $y]}, *spatial, *dish_contents, *out_note]
          - note: no_effect  # "Target must be a box, bowl, or plate", or a full drawer, bowl or plate
            do: []
  move_on:
    params: {x: {not_found: [table]}, y: {}}
    syntax: ["move|put {x} on|to|upon {y}"]
    render: [{when: [{eq: [$y, table]}], text: "move {x} to table"}, {text: "move {x} on {y}"}]
    pre:
      - *source_rules
      - *target_rules
      - when: [{not: {eq: [$y, table]}}]
        require: {not: {fact: [on, $x, $y]}}
        reason: already_there
        message: "rule 11: {x!r} is already on {y!r} (already completed)"
    effects:
      - cases:
          - *cannot_execute
          - *to_table
          - *box_off_table
          - when: [{category: [$y, [lid_box]]}, {not: {fact: [open, $y]}}]
            do: [{place: [$x, on, $y]}, *spatial, *dish_contents, *out_note]
          - when: [{category: [$y, [box, lid_box, drawer, bowl, plate]]}]  # dropped onto an open top: it falls in
            do: [{place: [$x, in, $y]}, *spatial, *dish_contents, *out_note]
          - note: no_completion  # dropped onto an asset or the cabinet: unsupported
            do: [{place: [$x, out, table]}, *spatial, *dish_contents]
  open:
    params:
      z:
        if_unknown:
          when: [{hook: {name: edge_text_contains, args: [$z]}}]
          reason: not_openable
          message: "{z!r} has no open/closed state"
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
    params:
      z:
        if_unknown:
          when: [{hook: {name: edge_text_contains, args: [$z]}}]
          reason: not_openable
          message: "{z!r} has no open/closed state"
    syntax: ["close {z}"]
    pre:
      - require: {affordance: [$z, openable]}
        reason: not_openable
        message: "{z!r} has no open/closed state"
      - require: {fact: [open, $z]}
        reason: already_closed
        message: "{z!r} is already closed"
    effects: [{del: [open, $z]}]

format: robosr.domain_task
version: 1
id: robosr/drawer
domain: robosr
instruction: "put the red cube in the lowest drawer and close it (the top drawer is open: drawer rule)"
optimal: 4
scene:
  wire:
    nodes: ["table", "short_cabinet", "short_cabinet/drawer_low(closed)", "short_cabinet/drawer_middle(closed)",
            "short_cabinet/drawer_high(open)", "red_cube1"]
    edges: ["short_cabinet(on)table", "red_cube1(on)table"]
goal: in(red_cube1, short_cabinet/drawer_low) & !open(short_cabinet/drawer_low)

format: robosr.domain_task
version: 1
id: gsr/drawer
domain: gsr
# the top drawer is open: the drawer rule makes it close before the low drawer can take the cube
instruction: put the red cube in the short_cabinet/drawer_low and close the short_cabinet/drawer_low
optimal: 4
scene:
  wire:
    nodes: ["table", "short_cabinet", "short_cabinet/drawer_low(closed)", "short_cabinet/drawer_middle(closed)",
            "short_cabinet/drawer_high(open)", "red_cube1"]
    edges: ["short_cabinet(on)table", "red_cube1(on)table"]
goal: in(red_cube1, short_cabinet/drawer_low) & !open(short_cabinet/drawer_low)

"""assist: the docking assistant that wires perception, planning and the chair together, with the
user in the loop. Its rooms, from the chair outward:

- docking/         the control code of autonomous docking
    stages         the one seam both loops use: perceive (a sensor and the map), plan, drive, is docked
    episode        the docking state machine (perceive, choose, plan, drive, refine, approach; outcomes)
    driver         tracks a trajectory at the controller rate on odometry and records the track
    controller     Kanayama tracking and the final settling creep
    candidate      a docking location in the odometry frame, and matching one to another
    sensing        the camera and the perception pipeline behind `perceive(odom, full) -> Percept`
    map_update     a frame's points as obstacle evidence (levelled on the floor, floor noise removed)
    location_memory what the chair remembers of locations out of view
    safety_filter  a blended command never drives into what the map holds
    perturb        injected perception errors for studies
    record, config what a loop hands back (with its ground-truth channel); config/episode.yaml
- intent/          which location the user wants, and how to help: pure reasoning, no world
    belief         the recursive Bayesian belief over locations from joystick input
    geometry       reaching a location (cost-to-go, approach guide), shared with the scripted users
    joystick       the input devices (proportional joystick, switches)
    blend          shared control: the user's and the robot's command mixed by confidence
    config         config/intent.yaml
- shared_control/  the shared-control loop (a class with one named step per part of a tick) and its record
- users/           scripted users for experiments: specs (the YAML schema), scripted (the policies),
                   route (the way round the furniture, for users who see the room)
- evaluation/      everything measured against the ground truth, from a loop's record: episode and
                   shared-control metrics, truth matching, perception scoring, scene diagnosis, the
                   exact map, perfect (oracle) perception
- draw/            pictures of episodes, beliefs and scored perception (imported by commands and experiments only)
- runner           builds the simulated world, the sensor and a loop, runs it, scores its record
- stack, outputs   every stage's config loaded once; where results are written (files, JSON)
- experiments/     the studies behind `dockassist experiment NAME`
- commands/, cli   the command line; nothing imports a command

tests/test_architecture.py holds these rooms to what docs/architecture.md says each may import.
"""

"""Perception: docking structures and safe docking locations in one depth frame.

The method is Jain & Argall's (Sec. III of "Automated Perception of Safe Docking Locations with
Alignment Information for Assistive Wheelchairs"), with its numbers as defaults
(config/perception.yaml). Entry point: `perception.pipeline.perceive`. Modules, in pipeline order:

- cloud_io      .pcd/.ply files and the checks every cloud passes
- gravity       the gravity-aligned frame: given pose, floor found in the cloud, or height and pitch
- surfaces      III-A horizontal tops at table height, split into structures
- shape         III-B rectangular or circular (Hough circle on the hull's grid)
- edges         III-C corners (minimum-area rectangle or Hough lines), edge samples and which were seen
- round_boundary III-D RANSAC circle and its boundary points
- rim_fit       III-D refined: the circle refitted where rays show the real rim, the rest as lower bounds
- objects       III-E.2 object anchors (plates, bowls, mugs)
- safe_locations III-E box sweep, free stretches, disjoint seats, observation, clear floor space
- visibility    ray reasoning on the depth image (was a point seen?)
- confidence    how much to trust a location
- docking       one structure from its points to its candidates
- types, config the dataclasses handed out and the settings
- draw          top-down picture of a result
- synthetic     ray-cast frames of known geometry (tests, benchmark)

A pure library: numpy arrays and small frozen dataclasses in and out; it never imports the
simulator or the planner.
"""

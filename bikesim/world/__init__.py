"""The world to ride in: courses (roads, gates, cones, landmarks), paths,
tasks and their scores. Geometry and rules only: drawing them is the
renderer's job."""

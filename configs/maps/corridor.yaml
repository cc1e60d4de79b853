# A sample ROS map_server map (nav2 reads it as is): a corridor 2.4 m wide and 9.8 m long
# (x from -0.9 to 8.9 m, y from -1.2 to 1.2 m) closed by walls 0.1 m thick, crossed at
# x = 3.9..4.1 m by a wall with a doorway 1 m wide (y = 0.1..1.1 m), so that the straight line
# y = 0 is blocked. Outside the walls the map is unknown (grey). 200 x 120 cells of 0.05 m:
# the image's bottom-left corner is at the origin (x, y, yaw) = (-1, -3, 0).
image: corridor.pgm
mode: trinary
resolution: 0.05
origin: [-1.0, -3.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196

# ROS layer: messages, the node, rostests. Filled in by the node issue; for now the package only declares itself.
catkin_package()

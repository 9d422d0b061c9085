"""The cell's shared ROS I/O layer, the bottom package every other package of ours builds on (see README.md):
node parameters, the node shell, ROS time, CDR and pre-serialised messages, message definitions, real time."""

# The paper's real-robot experiment: one room with 2 chairs, 1 sofa, 2 tables and 1 door.
layout: lab
num_rooms: 1
clutter: 3

# The largest apartments: six rooms.
layout: apartment
num_rooms: 6

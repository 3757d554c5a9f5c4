# A three-room apartment with the default furniture distributions.
layout: apartment
num_rooms: 3

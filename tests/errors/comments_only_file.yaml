# a mission will go here
# TODO

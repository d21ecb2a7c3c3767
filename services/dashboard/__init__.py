"""The live view: a web page that shows the robot, its reasons, and answers a click."""

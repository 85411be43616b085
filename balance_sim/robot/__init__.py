"""What the controller knows about the robot: names, model, observer."""

"""The whole-body IK's own tasks (mink tasks); mink's are used as they are."""

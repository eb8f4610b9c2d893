"""Running the robot: scenarios and scenario files, the closed-loop runners (one robot and N
robots), runs of a scenario on any plant, and the crash-safe sweep runner."""

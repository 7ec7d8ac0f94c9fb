//! What drives the robot: the demonstrator (grid planner and path follower),
//! the GMR tracking policy, closed-loop runs and their evaluation.

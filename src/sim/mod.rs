//! The closed-loop simulator of `spider-run sim`: a flat 2-D world of
//! rectangular obstacles, the ultrasonic ray, and the robot body moved by
//! each frame's body motion.

pub mod geometry;

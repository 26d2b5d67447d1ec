//! Hardware bodies: a scenario's `hardware` block carried out over YARP.

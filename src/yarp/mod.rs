//! A YARP client (text carrier): name server, RPC ports, Bottles.

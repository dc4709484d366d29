//! The simulated Jasmine IIIp world (see issue: arena_sim).

//! Plans, the inspection mission and operator commands.

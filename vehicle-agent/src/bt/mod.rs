//! Behaviour-tree engine and the Kelpie inspection tree.

//! The cavity between the outermost layer front and the kept octants:
//! closed, consistently oriented triangle shells for the tetrahedral mesher.

//! # pnf-sim: physics in the loop for the Probability Navigation Function

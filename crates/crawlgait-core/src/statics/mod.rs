//! Statics: gravity torques, contact-force distribution, and the pseudo-static torque table.

pub mod compare;
pub mod consistency;
pub mod gravity;
pub mod grid;
pub mod interpolate;
pub mod quasi_static;
pub mod table;
pub mod table_builder;

pub mod vrep;

//! A bed: the die, its grains, and the elementary moves every deposition is made of.
//!
//! - `state.rs`: the grains, their recorded supports, the grid and the queries that read them;
//! - `contacts.rs`: the contact query, with its memos;
//! - `moves.rs`: the moves (fall, roll, rest) of model.md, "Contacts, support points,
//!   rolling"; which contacts support a grain is `crate::support`;
//! - `flush.rs`: the parts of a many-sided roll made as flush landings in closed form;
//! - `rule.rs`: the contact rule (which touching bodies block a move), in one place.

mod contacts;
mod flush;
mod moves;
mod rule;
mod state;

pub use moves::{Clearance, MAX_SETTLE_MOVES, STOP_SHORT, Step};
pub use state::{Bed, Owner, Supports};

//! Dense index newtypes of the automaton's tables.
//!
//! Each id indexes one table of an [`crate::Automaton`]. Ids are handed out
//! by the automaton that owns the table, so the check path never needs a
//! cast or a bounds decision of its own; public functions that take an id
//! still look it up with `get`, so an id from another automaton yields
//! `None` (or a `?` when printed), never a panic.

use serde::Serialize;

macro_rules! id {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
        #[repr(transparent)]
        #[serde(transparent)]
        pub struct $name(pub(crate) u32);

        impl $name {
            /// The index as a `usize`.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// The id of table index `i`; tables are bounded far below
            /// `u32::MAX` at load (see [`crate::MAX_STATES`]).
            #[inline]
            pub(crate) fn from_index(i: usize) -> Self {
                Self(u32::try_from(i).unwrap_or(u32::MAX))
            }
        }
    };
}

id!(
    /// A mode of the automaton: one point of the product of the mode
    /// variables' values (mixed radix, the first mode variable most
    /// significant).
    StateId
);
id!(
    /// A mode variable of the automaton (its position in `[[fsm.mode]]`).
    ModeId
);
id!(
    /// A letter of the input alphabet: one concrete kind of step the panel
    /// model gives semantics to (an IR action, and for actions that take a
    /// named parameter, one position or verb).
    InputId
);
id!(
    /// A declared action class (`[[fsm.action]]`): a pattern over
    /// primitive × control × argument naming a set of inputs.
    ActionClassId
);
id!(
    /// A table entry with an id and cited clauses (a mode, transition, via,
    /// forbid, guard, fault or unreachable entry).
    EntryId
);

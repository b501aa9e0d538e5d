//! Dense index newtypes. Each indexes one table of a [`crate::Model`]; the
//! model validates every id it hands out, so indexing with them cannot fail.

use serde::{Deserialize, Serialize};

macro_rules! id {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        #[repr(transparent)]
        #[serde(transparent)]
        pub struct $name(pub u32);

        impl $name {
            /// The index as a `usize`.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// The id of table index `i`.
            #[inline]
            pub fn from_index(i: usize) -> Self {
                debug_assert!(i <= u32::MAX as usize);
                Self(i as u32)
            }
        }
    };
}

id!(
    /// A state variable of a panel model.
    VarId
);
id!(
    /// A control (button, selector, toggle, knob, indicator, display).
    ControlId
);
id!(
    /// An action: the semantics of one primitive on one control.
    ActionId
);
id!(
    /// A derived atom declared in the spec's `[[atom]]` list.
    DerivedId
);
id!(
    /// An interned name used as a step argument (position, mode, verb, check).
    SymbolId
);

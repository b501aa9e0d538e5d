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

/// FNV-1a, the hasher of the model's name tables: the keys are short
/// names from a trusted spec, where SipHash's DoS resistance buys nothing
/// and costs most of a step's resolution time.
#[derive(Clone, Copy, Debug)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl std::hash::Hasher for Fnv {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// A `HashMap` with the FNV-1a hasher.
pub type FnvMap<K, V> = std::collections::HashMap<K, V, std::hash::BuildHasherDefault<Fnv>>;

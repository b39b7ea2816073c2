//! Declarative macros that turn a field table (as in imc.md) into a message struct and its codec.
//! They generate code only; the wire rules live in `field.rs` and `wire.rs`.

/// An IMC u8/u16 enumeration as an open newtype: named constants for the documented values, and
/// any other value still representable so a valid packet from a newer peer is never rejected.
macro_rules! imc_enum {
    (
        $(#[$meta:meta])*
        $name:ident($repr:ty) {
            $( $(#[$vmeta:meta])* $var:ident = $val:literal ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
        pub struct $name(pub $repr);

        impl $name {
            $( $(#[$vmeta])* pub const $var: $name = $name($val); )*

            /// Every documented value, in order.
            pub const KNOWN: &'static [$name] = &[$( $name($val) ),*];

            /// The documented name of this value, if it has one.
            pub fn name(self) -> Option<&'static str> {
                match self.0 {
                    $( $val => Some(stringify!($var)), )*
                    _ => None,
                }
            }
        }

        impl ::core::fmt::Debug for $name {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                match self.name() {
                    Some(n) => write!(f, "{}::{}", stringify!($name), n),
                    None => write!(f, "{}({})", stringify!($name), self.0),
                }
            }
        }

        impl From<$repr> for $name {
            fn from(v: $repr) -> Self {
                $name(v)
            }
        }

        impl From<$name> for $repr {
            fn from(v: $name) -> Self {
                v.0
            }
        }

        impl $crate::field::Field for $name {
            fn put(
                &self,
                w: &mut $crate::wire::Writer,
                depth: usize,
            ) -> Result<(), $crate::error::EncodeError> {
                $crate::field::Field::put(&self.0, w, depth)
            }
            fn get(
                r: &mut $crate::wire::Reader<'_>,
                depth: usize,
            ) -> Result<Self, $crate::error::DecodeError> {
                Ok($name($crate::field::Field::get(r, depth)?))
            }
            fn value(&self) -> $crate::field::FieldValue<'_> {
                $crate::field::Field::value(&self.0)
            }
        }

        #[cfg(feature = "testgen")]
        impl $crate::testgen::Generate for $name {
            fn generate(g: &mut $crate::testgen::Gen, depth: usize) -> Self {
                if g.chance(0.8) {
                    g.pick(Self::KNOWN).unwrap_or_default()
                } else {
                    $name(<$repr as $crate::testgen::Generate>::generate(g, depth))
                }
            }
        }
    };
}

/// An IMC message: a struct with the listed fields in wire order, its id and name, and its codec.
macro_rules! imc_message {
    (
        $(#[$meta:meta])*
        $name:ident = $id:literal {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Default)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $ty, )*
        }

        impl $crate::messages::MessageType for $name {
            const ID: u16 = $id;
            const NAME: &'static str = stringify!($name);
        }

        impl $crate::field::Fields for $name {
            #[allow(unused_variables)]
            fn write_fields(
                &self,
                w: &mut $crate::wire::Writer,
                depth: usize,
            ) -> Result<(), $crate::error::EncodeError> {
                $(
                    $crate::field::Field::put(&self.$field, w, depth).map_err(|e| {
                        e.in_field(stringify!($name), $crate::field::field_name(stringify!($field)))
                    })?;
                )*
                Ok(())
            }

            #[allow(unused_variables)]
            fn read_fields(
                r: &mut $crate::wire::Reader<'_>,
                depth: usize,
            ) -> Result<Self, $crate::error::DecodeError> {
                Ok($name {
                    $(
                        $field: $crate::field::Field::get(r, depth).map_err(|e| {
                            e.in_field(stringify!($name), $crate::field::field_name(stringify!($field)))
                        })?,
                    )*
                })
            }

            fn field_values(&self) -> Vec<(&'static str, $crate::field::FieldValue<'_>)> {
                vec![$( ($crate::field::field_name(stringify!($field)), $crate::field::Field::value(&self.$field)) ),*]
            }
        }

        impl From<$name> for $crate::messages::Message {
            fn from(m: $name) -> Self {
                $crate::messages::Message::$name(m)
            }
        }

        #[cfg(feature = "testgen")]
        impl $crate::testgen::Generate for $name {
            #[allow(unused_variables)]
            fn generate(g: &mut $crate::testgen::Gen, depth: usize) -> Self {
                $name { $( $field: $crate::testgen::Generate::generate(g, depth), )* }
            }
        }
    };
}

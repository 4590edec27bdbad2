//! A channel's field: name, unit, description and how its value is read and typed.
//! The channels ([`super::channels`]) are lists of these; the JSON Schema, the protobuf
//! descriptor and both message encoders walk the same list.

use sedof_core::problem::quantity::{Quantity, Read};
use sedof_core::problem::Sample;

/// How a field's value is read and typed.
pub enum Get<T> {
    /// Always a finite number.
    Num(fn(&T) -> f64),
    /// A number, left out of the message where undefined.
    Opt(fn(&T) -> Option<f64>),
    /// A non-negative integer.
    Int(fn(&T) -> u64),
    /// A boolean.
    Bool(fn(&T) -> bool),
    /// A string, with its allowed values (empty: any).
    Str(fn(&T) -> &'static str, &'static [&'static str]),
}

impl<T> Clone for Get<T> {
    fn clone(&self) -> Self {
        match self {
            Get::Num(g) => Get::Num(*g),
            Get::Opt(g) => Get::Opt(*g),
            Get::Int(g) => Get::Int(*g),
            Get::Bool(g) => Get::Bool(*g),
            Get::Str(g, v) => Get::Str(*g, v),
        }
    }
}

/// One property of a channel's messages.
pub struct Field<T> {
    pub(crate) name: &'static str,
    pub(crate) unit: &'static str,
    pub(crate) doc: &'static str,
    pub(crate) get: Get<T>,
}

impl<T> Clone for Field<T> {
    fn clone(&self) -> Self {
        Field { name: self.name, unit: self.unit, doc: self.doc, get: self.get.clone() }
    }
}

impl Field<Sample> {
    /// The field of a sample quantity.
    pub(crate) fn of(q: &Quantity) -> Self {
        let get = match q.read {
            Read::Num(g) => Get::Num(g),
            Read::Opt(g) => Get::Opt(g),
        };
        Field { name: q.name, unit: q.unit, doc: q.doc, get }
    }
}

impl<T> Field<T> {
    /// A field `name` (a plain identifier) in `unit` (`1` if dimensionless), described by
    /// `doc` (without the unit), read by `get`.
    pub const fn new(name: &'static str, unit: &'static str, doc: &'static str, get: Get<T>) -> Self {
        Field { name, unit, doc, get }
    }

    /// The field of sample quantity `name` of the quantity table (its unit and
    /// description), read from a `T` by `get`; `None` if the table has no such quantity.
    pub fn quantity(name: &str, get: Get<T>) -> Option<Self> {
        sedof_core::problem::quantity::find(name).map(|q| Field { name: q.name, unit: q.unit, doc: q.doc, get })
    }
}

/// A field (short for [`Field::new`] in the field lists of the step and event channels).
pub(crate) const fn f<T>(name: &'static str, unit: &'static str, doc: &'static str, get: Get<T>) -> Field<T> {
    Field::new(name, unit, doc, get)
}

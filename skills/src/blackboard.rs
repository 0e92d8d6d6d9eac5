//! The blackboard: typed entries shared by the ports of a running tree.
//!
//! Scopes are resolved once, when a [`crate::Tree`] is built: every `{key}` a
//! port names becomes one slot, following the SubTree remappings up through the
//! scopes. Ticking only indexes slots.

use crate::ports::{PortData, PortDirection, PortType, PortValue};

/// One blackboard entry.
#[derive(Debug, Clone)]
pub(crate) struct Slot {
    /// The key with its scope path, for messages (`task/route[2]/waypoint`).
    pub key: String,
    /// The type the first port bound to it declares.
    pub ty: Option<PortType>,
    /// The value, once written (or set by a SubTree literal).
    pub value: Option<PortValue>,
}

/// Every entry of a tree.
#[derive(Debug, Clone, Default)]
pub(crate) struct Blackboard {
    pub slots: Vec<Slot>,
}

/// Where a port's value comes from.
#[derive(Debug, Clone)]
pub(crate) enum Binding {
    /// A constant from the XML or the port's default, parsed to the port's type.
    Literal(PortValue),
    /// A blackboard slot.
    Slot(usize),
}

/// One port of one node, bound.
#[derive(Debug, Clone)]
pub(crate) struct PortBinding {
    pub name: String,
    pub ty: PortType,
    pub direction: PortDirection,
    pub binding: Binding,
}

/// Reads a port by name.
pub(crate) fn read_port<T: PortData>(
    ports: &[PortBinding],
    bb: &Blackboard,
    name: &str,
) -> Result<T, String> {
    let port = ports
        .iter()
        .find(|p| p.name == name)
        .ok_or_else(|| "the node declares no such port".to_string())?;
    if !port.direction.reads() {
        return Err("is an output port; it cannot be read".to_string());
    }
    if port.ty != T::TYPE {
        return Err(format!(
            "is a {} port, read as {}",
            port.ty.name(),
            T::TYPE.name()
        ));
    }
    let value = match &port.binding {
        Binding::Literal(v) => v.clone(),
        Binding::Slot(i) => {
            let slot = &bb.slots[*i];
            match &slot.value {
                Some(v) => v
                    .coerce(T::TYPE)
                    .map_err(|e| format!("{{{}}} {e}", slot.key))?,
                None => {
                    return Err(format!(
                        "blackboard entry {{{}}} was never written",
                        slot.key
                    ));
                }
            }
        }
    };
    T::from_value(value).ok_or_else(|| format!("does not hold a {}", T::TYPE.name()))
}

/// Writes a port by name.
pub(crate) fn write_port<T: PortData>(
    ports: &[PortBinding],
    bb: &mut Blackboard,
    name: &str,
    value: T,
) -> Result<(), String> {
    let port = ports
        .iter()
        .find(|p| p.name == name)
        .ok_or_else(|| "the node declares no such port".to_string())?;
    if port.direction == PortDirection::Input {
        return Err("is an input port; it cannot be written".to_string());
    }
    if port.ty != T::TYPE {
        return Err(format!(
            "is a {} port, written as {}",
            port.ty.name(),
            T::TYPE.name()
        ));
    }
    match &port.binding {
        Binding::Slot(i) => {
            bb.slots[*i].value = Some(value.into_value());
            Ok(())
        }
        Binding::Literal(_) => Err("is bound to a literal, not a {key}".to_string()),
    }
}

//! Entity parameter messages: how a console (or a plan's start and end actions) reads and sets
//! the parameters of a vehicle's entities, e.g. a sidescan's `Active` and `Range`, and
//! EntityActivationState, how an entity reports whether it is active.
//! Field order and types as IMC.xml (5.4.31) lists them; no behaviour beyond the wire layout.

imc_message! {
    /// One parameter of an entity, by name, its value as text (`true`, `30`, ...).
    EntityParameter = 801 {
        name: String,
        value: String,
    }
}

imc_message! {
    /// The parameters of entity `name`, as reported.
    EntityParameters = 802 {
        name: String,
        params: Vec<EntityParameter>,
    }
}

imc_message! {
    /// Ask for the parameters of entity `name` (`visibility`: user or developer; `scope`:
    /// global, idle, plan or maneuver).
    QueryEntityParameters = 803 {
        name: String,
        visibility: String,
        scope: String,
    }
}

imc_message! {
    /// Set parameters of entity `name`; Neptus puts one per payload in a maneuver's start actions
    /// (e.g. `Sidescan`: `Active` = `true`, `Range` = `30`).
    SetEntityParameters = 804 {
        name: String,
        params: Vec<EntityParameter>,
    }
}

imc_message! {
    /// Make entity `name`'s current parameters its defaults.
    SaveEntityParameters = 805 {
        name: String,
    }
}

imc_message! {
    /// Save entity `name`'s parameters, to be restored by PopEntityParameters.
    PushEntityParameters = 811 {
        name: String,
    }
}

imc_message! {
    /// Restore entity `name`'s parameters saved by the last PushEntityParameters.
    PopEntityParameters = 812 {
        name: String,
    }
}

imc_enum! {
    /// EntityActivationState.state.
    ActivationState(u8) {
        INACTIVE = 0, ACTIVE = 1, ACT_IP = 2, ACT_DONE = 3, ACT_FAIL = 4,
        DEACT_IP = 5, DEACT_DONE = 6, DEACT_FAIL = 7,
    }
}

imc_message! {
    /// Whether the sending entity is active (a payload switched on), or changing.
    EntityActivationState = 14 {
        state: ActivationState,
        error: String,
    }
}

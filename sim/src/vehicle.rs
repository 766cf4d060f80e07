//! The simulated vehicle: itpms-core's [`VehicleDescription`], the one description of the car
//! the supervisor and the detectors read too, from a vehicle TOML file.
//!
//! Every field has a default (the default vehicle: a 1580 kg front-wheel-drive saloon whose
//! four corners are the thesis's quarter car, Table 4.1), so a file names only what differs.
//! Unknown fields are errors, and so are values out of range; both name the field.

use std::path::Path;

use itpms_core::VehicleDescription;

use crate::SimError;

/// Reads a vehicle TOML file; errors name the file and the field.
pub fn from_file(path: &Path) -> Result<VehicleDescription, SimError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SimError::Vehicle(format!("cannot read {}: {e}", path.display())))?;
    from_toml(&text).map_err(|e| match e {
        SimError::Vehicle(m) => SimError::Vehicle(format!("{}: {m}", path.display())),
        other => other,
    })
}

/// Parses and checks a vehicle TOML text.
pub fn from_toml(text: &str) -> Result<VehicleDescription, SimError> {
    let vehicle: VehicleDescription = toml::from_str(text).map_err(|e| {
        let msg = e.message().trim().to_string();
        let at = e
            .span()
            .map(|s| {
                let line = text.get(..s.start).map_or(0, |t| t.lines().count().max(1));
                format!(" (line {line})")
            })
            .unwrap_or_default();
        SimError::Vehicle(format!("{msg}{at}"))
    })?;
    vehicle
        .check()
        .map_err(|e| SimError::Vehicle(e.to_string()))?;
    Ok(vehicle)
}

/// `vehicle` as a TOML text with every field given (the tyres' derived values filled in).
pub fn to_toml(vehicle: &VehicleDescription) -> String {
    toml::to_string(&vehicle.explicit()).unwrap_or_default()
}

/// The default vehicle as a TOML text (every field).
pub fn default_toml() -> String {
    to_toml(&VehicleDescription::default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_through_toml() {
        let text = default_toml();
        let read = from_toml(&text).unwrap();
        assert_eq!(read.explicit(), VehicleDescription::default().explicit());
        assert_eq!(
            read.tyre(itpms_core::Axle::Rear),
            VehicleDescription::default().tyre(itpms_core::Axle::Rear)
        );
        // Each corner of the default vehicle is the thesis's quarter car.
        let v = VehicleDescription::default();
        assert!((v.sprung_mass_kg() / 4.0 - 350.0).abs() < 1e-9);
    }

    #[test]
    fn bad_files_name_the_field() {
        let e = from_toml("curb_mass_kg = -3").unwrap_err().to_string();
        assert!(e.contains("curb_mass_kg"), "{e}");
        let e = from_toml("[front]\nspring_n_per_m = 0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("front.spring_n_per_m"), "{e}");
        let e = from_toml("wheel_base = 2.7").unwrap_err().to_string();
        assert!(e.contains("wheel_base"), "{e}");
        let e = from_toml("wheelbase_m = \"long\"").unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
        let e = from_toml("[sensors]\ngps_rate_hz = 50")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sensors.gps_rate_hz"), "{e}");
        let e = from_toml("[tyre]\nunloaded_radius_m = 0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unloaded_radius_m"), "{e}");
        let e = from_toml("[tyre]\nsize = \"205/55\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("tyre size") && e.contains("line 2"), "{e}");
        let e = from_toml("front_weight_share = 0.9")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("front_weight_share") && e.contains("[0.3, 0.75]"),
            "{e}"
        );
        let e = from_toml("[rear]\nplacard_pressure_kpa = 90")
            .unwrap_err()
            .to_string();
        assert!(e.contains("rear.placard_pressure_kpa"), "{e}");
    }
}

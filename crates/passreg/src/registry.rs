//! The built-in methods, registered once: each one's [`Method`] (whose description its
//! estimator states) and its factory. Everything that lists the methods or finds one by
//! name reads this list: [`Method::all`], [`Method::from_name`], parsing (`"ml".parse()`),
//! deserialising (`"method": "ml"`), the names in error messages ("expected ml, mlr or
//! mmlr") and [`crate::settings::build_estimator`].
//!
//! Adding a method: its estimator (a module implementing [`crate::Estimator`]), its
//! description beside it (a [`crate::estimator::MethodDescription`] and a `Method`
//! constant), and one entry in [`METHODS`] with its factory.

use std::sync::LazyLock;

use crate::error::Result;
use crate::estimator::{Estimator, Method};
use crate::settings::{EstimatorSettings, build_ml, build_mlr};

/// A registered method: the method and how to build its estimator from the settings.
pub(crate) struct Registration {
    /// The method (its description).
    pub method: Method,
    /// Its factory: the estimator of the method with the settings, checked by its
    /// configuration (called by [`crate::settings::build_estimator`]).
    pub build: fn(Method, &EstimatorSettings) -> Result<Box<dyn Estimator>>,
}

/// The registered methods, in report order.
static METHODS: [Registration; 3] = [
    Registration {
        method: Method::Ml,
        build: build_ml,
    },
    Registration {
        method: Method::Mlr,
        build: build_mlr,
    },
    Registration {
        method: Method::Mmlr,
        build: build_mlr,
    },
];

/// The names of the registered methods, in report order (serde's list of expected names).
static NAMES: LazyLock<Vec<&'static str>> =
    LazyLock::new(|| Method::all().map(Method::name).collect());

/// The registration of `method`. Every [`Method`] constant of the crate is registered (a
/// test checks it), so the lookup cannot fail for one of them.
pub(crate) fn registration(method: Method) -> &'static Registration {
    METHODS
        .iter()
        .find(|r| r.method == method)
        .expect("every method is registered")
}

impl Method {
    /// Every registered method, in report order (`ml`, `mlr`, `mmlr`).
    pub fn all() -> impl ExactSizeIterator<Item = Method> + Clone {
        METHODS.iter().map(|r| r.method)
    }

    /// The registered method named `name` (exactly, as [`Method::name`] gives it).
    pub fn from_name(name: &str) -> Option<Method> {
        Method::all().find(|m| m.name() == name)
    }

    /// The registered names for a message: `ml, mlr or mmlr`.
    pub fn expected_names() -> String {
        match NAMES.split_last() {
            Some((last, [])) => (*last).to_string(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    /// A registered method by name, ignoring case and surrounding spaces.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let name = s.trim().to_ascii_lowercase();
        Method::from_name(&name).ok_or_else(|| {
            format!(
                "unknown method \"{name}\" (expected {})",
                Method::expected_names()
            )
        })
    }
}

impl<'de> serde::Deserialize<'de> for Method {
    /// A registered method's exact name (`"ml"`); another is refused as serde refuses an
    /// unknown variant.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Method::from_name(&name)
            .ok_or_else(|| serde::de::Error::unknown_variant(&name, NAMES.as_slice()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_round_trips_name_description_name() {
        let names: Vec<&str> = Method::all().map(Method::name).collect();
        assert_eq!(names, ["ml", "mlr", "mmlr"]);
        for m in Method::all() {
            let d = m.description();
            assert_eq!(Method::from_name(d.name), Some(m));
            assert_eq!(d.name.parse::<Method>(), Ok(m));
            assert_eq!(
                format!(" {} ", d.name.to_uppercase()).parse::<Method>(),
                Ok(m)
            );
            assert_eq!(m.to_string(), d.name);
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", d.name));
            assert_eq!(serde_json::from_str::<Method>(&json).unwrap(), m);
            assert!(std::ptr::eq(registration(m).method.description(), d));
            assert!(!d.label.is_empty() && !d.summary.is_empty());
            assert!(d.math_section.starts_with('§'));
        }
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len());
    }

    #[test]
    fn unknown_names_list_the_registered_ones() {
        assert_eq!(Method::expected_names(), "ml, mlr or mmlr");
        assert_eq!(
            "Newton".parse::<Method>().unwrap_err(),
            "unknown method \"newton\" (expected ml, mlr or mmlr)"
        );
        let e = serde_json::from_str::<Method>("\"ML\"").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("unknown variant `ML`, expected one of `ml`, `mlr`, `mmlr`"),
            "{e}"
        );
        assert!(serde_json::from_str::<Method>("3").is_err());
    }

    #[test]
    fn every_registered_method_builds_an_estimator_of_its_own() {
        let settings = EstimatorSettings::default();
        for m in Method::all() {
            let e = (registration(m).build)(m, &settings).unwrap();
            assert_eq!(e.method(), m);
            assert!(std::ptr::eq(e.description(), m.description()));
        }
    }

    /// What a description says its method does, the method's estimate does: a cost, a
    /// start that moves the iteration, the lists of the units substituted and skipped (on
    /// the paper's scenario).
    #[test]
    fn every_description_states_what_its_estimator_does() {
        use crate::estimator::MethodDetails;
        use crate::scenario::Scenario;
        use crate::simulation::{run_rng, simulate_measurements};
        let scenario = Scenario::paper();
        let m = simulate_measurements(&scenario, &mut run_rng(5, 0));
        let settings = EstimatorSettings::for_scenario(&scenario);
        let start = vec![0.01; scenario.sensors.len()];
        for method in Method::all() {
            let c = method.capabilities();
            let e = (registration(method).build)(method, &settings).unwrap();
            let plain = e.estimate(&scenario.sensors, &m).unwrap();
            let started = e
                .estimate_from(&scenario.sensors, &m, Some(&start))
                .unwrap();
            assert_eq!(plain.cost.is_some(), c.has_cost, "{method}");
            assert_eq!(
                started.history_rad[0].as_slice() == start.as_slice(),
                c.uses_start,
                "{method}"
            );
            assert_eq!(
                matches!(plain.details, MethodDetails::Mlr(_)),
                c.primary_pair,
                "{method}"
            );
        }
    }
}

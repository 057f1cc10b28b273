//! serde round trips and validation on load (feature `serde`), through TOML.

use serde::{Deserialize, Serialize};
use ts_fuzzy::{Direction, Error, GridModel, Partition, SingletonModel};

fn round_trip<T>(value: &T) -> T
where
    T: Serialize + for<'de> Deserialize<'de>,
{
    let text = toml::to_string(value).unwrap();
    toml::from_str(&text).unwrap()
}

/// The message of a failed load, which must carry the constructor's error.
fn load_error<T: for<'de> Deserialize<'de> + std::fmt::Debug>(text: &str) -> String {
    toml::from_str::<T>(text).unwrap_err().to_string()
}

#[test]
fn models_round_trip_exactly() {
    let p = Partition::new(vec![-1.0, 0.1, 0.7, 3.0]).unwrap();
    assert_eq!(round_trip(&p), p);
    let u = Partition::uniform(0.0, 1.0, 11).unwrap();
    let back = round_trip(&u);
    assert_eq!(back, u);
    assert!(back.is_uniform());
    let m = SingletonModel::new(p.clone(), vec![0.3, -2.0, 1.0 / 3.0, 5e-300]).unwrap();
    assert_eq!(round_trip(&m), m);
    let g = GridModel::new(
        3,
        vec![(2, p), (0, Partition::uniform(0.0, 1.0, 2).unwrap())],
        vec![1, 0],
        (0..24).map(|i| f64::from(i) * 0.1).collect(),
    )
    .unwrap();
    assert_eq!(round_trip(&g), g);

    #[derive(Serialize, Deserialize, PartialEq, Debug)]
    struct Settings {
        direction: Direction,
    }
    let s = Settings {
        direction: Direction::Decreasing,
    };
    assert_eq!(round_trip(&s), s);
}

#[test]
fn the_file_format_is_the_defining_data() {
    let m: SingletonModel =
        toml::from_str("consequents = [0.0, 1.0, 4.0]\n[partition]\ncores = [0.0, 1.0, 2.0]\n")
            .unwrap();
    assert_eq!(m.eval(1.5), 2.5);
    let g: GridModel = toml::from_str(
        r#"
        inputs = 2
        regressors = []
        params = [0.0, 1.0, 10.0, 11.0]
        [[antecedents]]
        input = 1
        partition = { cores = [0.0, 1.0] }
        [[antecedents]]
        input = 0
        partition = { cores = [0.0, 2.0] }
        "#,
    )
    .unwrap();
    // x_2 is the first antecedent: y(x_1 = 1, x_2 = 0.5) = 0.5 (0.5) + 0.5 (10.5).
    assert_eq!(g.eval(&[1.0, 0.5]).unwrap(), 5.5);
}

#[test]
fn invalid_files_are_rejected_by_the_constructors() {
    let cases: [(&str, Error); 3] = [
        ("cores = [0.0, 2.0, 1.0]", Error::NotIncreasing { index: 2 }),
        ("cores = [0.0]", Error::TooFewSets { found: 1 }),
        ("cores = [0.0, nan]", Error::NonFinite { index: 1 }),
    ];
    for (text, e) in cases {
        let msg = load_error::<Partition>(text);
        assert!(msg.contains(&e.to_string()), "{text}: {msg}");
    }
    let msg = load_error::<SingletonModel>(
        "consequents = [0.0, 1.0]\n[partition]\ncores = [0.0, 1.0, 2.0]\n",
    );
    let e = Error::LengthMismatch {
        expected: 3,
        found: 2,
    };
    assert!(msg.contains(&e.to_string()), "{msg}");
    let msg = load_error::<SingletonModel>(
        "consequents = [0.0, inf, 1.0]\n[partition]\ncores = [0.0, 1.0, 2.0]\n",
    );
    assert!(
        msg.contains(&Error::NonFinite { index: 1 }.to_string()),
        "{msg}"
    );
    // A bad nested partition fails at the partition.
    let msg =
        load_error::<SingletonModel>("consequents = [0.0, 1.0]\n[partition]\ncores = [1.0, 1.0]\n");
    assert!(
        msg.contains(&Error::NotIncreasing { index: 1 }.to_string()),
        "{msg}"
    );
    let msg = load_error::<GridModel>(
        "inputs = 1\nregressors = [1]\nparams = [0.0, 0.0, 0.0, 0.0]\n\
         [[antecedents]]\ninput = 0\npartition = { cores = [0.0, 1.0] }\n",
    );
    let e = Error::BadInputIndex {
        index: 1,
        inputs: 1,
    };
    assert!(msg.contains(&e.to_string()), "{msg}");
    // Unknown fields are typos, not silently ignored data.
    let msg = load_error::<Partition>("cores = [0.0, 1.0]\ncentres = [2.0]");
    assert!(msg.contains("unknown field"), "{msg}");
}

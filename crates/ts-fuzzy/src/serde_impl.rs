//! serde support (feature `serde`): every model is written as its defining
//! data and read back through its validating constructor, so a file with
//! non-increasing cores, a wrong length or a NaN is an error on load, never
//! a model that breaks the invariants.

use serde::{Deserialize, Serialize};

use crate::{Error, GridModel, Partition, SingletonModel};

/// `{ cores = [...] }`
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PartitionRaw {
    cores: Vec<f64>,
}

impl TryFrom<PartitionRaw> for Partition {
    type Error = Error;
    fn try_from(raw: PartitionRaw) -> Result<Self, Error> {
        Partition::new(raw.cores)
    }
}

impl From<Partition> for PartitionRaw {
    fn from(p: Partition) -> Self {
        PartitionRaw {
            cores: p.cores().to_vec(),
        }
    }
}

/// `{ partition = { cores = [...] }, consequents = [...] }`
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SingletonRaw {
    partition: Partition,
    consequents: Vec<f64>,
}

impl TryFrom<SingletonRaw> for SingletonModel {
    type Error = Error;
    fn try_from(raw: SingletonRaw) -> Result<Self, Error> {
        SingletonModel::new(raw.partition, raw.consequents)
    }
}

impl From<SingletonModel> for SingletonRaw {
    fn from(m: SingletonModel) -> Self {
        let (partition, consequents) = m.into_parts();
        SingletonRaw {
            partition,
            consequents,
        }
    }
}

/// One antecedent of a grid model: the input it reads and its partition.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AntecedentRaw {
    input: usize,
    partition: Partition,
}

/// `{ inputs, antecedents = [{ input, partition }], regressors = [...], params = [...] }`
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GridRaw {
    inputs: usize,
    antecedents: Vec<AntecedentRaw>,
    regressors: Vec<usize>,
    params: Vec<f64>,
}

impl TryFrom<GridRaw> for GridModel {
    type Error = Error;
    fn try_from(raw: GridRaw) -> Result<Self, Error> {
        let antecedents = raw
            .antecedents
            .into_iter()
            .map(|a| (a.input, a.partition))
            .collect();
        GridModel::new(raw.inputs, antecedents, raw.regressors, raw.params)
    }
}

impl From<GridModel> for GridRaw {
    fn from(m: GridModel) -> Self {
        GridRaw {
            inputs: m.inputs(),
            antecedents: m
                .antecedents()
                .iter()
                .map(|(input, partition)| AntecedentRaw {
                    input: *input,
                    partition: partition.clone(),
                })
                .collect(),
            regressors: m.regressors().to_vec(),
            params: m.params().to_vec(),
        }
    }
}

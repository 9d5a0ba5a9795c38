//! A [`Client`] as the logger's sample source (the `recorder` feature): `stampctl log` and
//! the system tests' logger hand it to [`recorder::LogReceiver`] as it is.

use shm_schema::{EstimateSample, RawSnapshot};

use crate::{Client, ClientError};

impl recorder::SampleSource for Client {
    type Error = ClientError;
    fn receive_raw(&mut self) -> Result<Option<RawSnapshot>, ClientError> {
        Client::receive_raw(self)
    }
    fn receive_estimate(&mut self) -> Result<Option<EstimateSample>, ClientError> {
        Client::receive_estimate(self)
    }
}

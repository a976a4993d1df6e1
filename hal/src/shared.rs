//! Every HAL trait for `Arc<T>` and `Box<T>` (T possibly `dyn`), so a shared device can be
//! wrapped (e.g. by [`crate::SafeArm`]) or handed on without newtypes.

use std::sync::Arc;
use std::time::Duration;

use crate::{
    Arm, Camera, CameraIntrinsics, Clock, Frame, Gripper, GripperState, HalError, JointLimit,
    JointState, JointTrajectory, MotionHandle, Observed, Point, Pose, Speech, Time, Utterance,
    World,
};

macro_rules! forward {
    ($($ptr:ident),*) => {$(
        impl<T: Arm + ?Sized> Arm for $ptr<T> {
            fn name(&self) -> &str { (**self).name() }
            fn joint_names(&self) -> Vec<String> { (**self).joint_names() }
            fn limits(&self) -> Vec<JointLimit> { (**self).limits() }
            fn joint_state(&self) -> Result<JointState, HalError> { (**self).joint_state() }
            fn send_trajectory(&self, t: JointTrajectory) -> Result<Box<dyn MotionHandle>, HalError> {
                (**self).send_trajectory(t)
            }
            fn stop(&self) -> Result<(), HalError> { (**self).stop() }
        }

        impl<T: Gripper + ?Sized> Gripper for $ptr<T> {
            fn name(&self) -> &str { (**self).name() }
            fn open(&self) -> Result<Box<dyn MotionHandle>, HalError> { (**self).open() }
            fn grip(&self, force: f64) -> Result<Box<dyn MotionHandle>, HalError> { (**self).grip(force) }
            fn state(&self) -> Result<GripperState, HalError> { (**self).state() }
        }

        impl<T: Camera + ?Sized> Camera for $ptr<T> {
            fn name(&self) -> &str { (**self).name() }
            fn frame_id(&self) -> String { (**self).frame_id() }
            fn intrinsics(&self) -> Result<CameraIntrinsics, HalError> { (**self).intrinsics() }
            fn next_frame(&self, timeout: Duration) -> Result<Frame, HalError> { (**self).next_frame(timeout) }
        }

        impl<T: Speech + ?Sized> Speech for $ptr<T> {
            fn say(&self, text: &str) -> Result<(), HalError> { (**self).say(text) }
            fn listen(&self, timeout: Duration) -> Result<Option<Utterance>, HalError> { (**self).listen(timeout) }
        }

        impl<T: Clock + ?Sized> Clock for $ptr<T> {
            fn now(&self) -> Time { (**self).now() }
            fn sleep_until(&self, t: Time) -> Result<(), HalError> { (**self).sleep_until(t) }
        }

        impl<T: World + ?Sized> World for $ptr<T> {
            fn frame(&self) -> &str { (**self).frame() }
            fn base_from_world(&self) -> Pose { (**self).base_from_world() }
            fn objects(&self) -> Result<Vec<Observed>, HalError> { (**self).objects() }
            fn object(&self, name: &str) -> Result<Observed, HalError> { (**self).object(name) }
            fn hands(&self) -> Result<Vec<Observed>, HalError> { (**self).hands() }
            fn placed(&self, object: &str, at: Point, stamp: Time) -> Result<(), HalError> {
                (**self).placed(object, at, stamp)
            }
        }
    )*};
}

forward!(Arc, Box);

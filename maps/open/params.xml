<Parameters SimTime="1800" CycleTime="50" BeaconSensor="On" ScoreSensor="On"/>
